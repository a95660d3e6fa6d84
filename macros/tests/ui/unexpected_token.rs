// An item that runs into the next one without its `;`: the error points at the token found instead.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A
    derive acc = dd[A](p);
}

fn main() {}
