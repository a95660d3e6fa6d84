// A vector plus a scalar: the error points at the sum.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    scalar m;
    derive acc = dd[A](p) + m;
}

fn main() {}
