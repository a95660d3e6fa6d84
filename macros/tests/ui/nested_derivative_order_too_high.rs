// Derivatives nested to order 9 in all: the error points at the inner one, where the limit is passed.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive jerk = dd[A](d[A; 7](p));
}

fn main() {}
