// An equation whose quantity is a scalar: the error points at the quantity.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive acc = dot(p, d[A](p));
}

fn main() {}
