// A ninth derivative, above the order limit of 8: the error points at the derivative.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive jerk = d[A; 9](p);
}

fn main() {}
