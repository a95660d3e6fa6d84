// A float literal, where coefficients are exact rationals: the error points at the literal.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive acc = 0.5 * dd[A](p);
}

fn main() {}
