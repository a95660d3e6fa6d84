// `/` by zero: the error points at the divisor.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive acc = dd[A](p) / 0;
}

fn main() {}
