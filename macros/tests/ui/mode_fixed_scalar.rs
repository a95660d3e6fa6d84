// A mode that holds a scalar fixed: only a vector can be fixed, the error points at the scalar.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    scalar m;
    mode still { fixed m; }
    derive acc = dd[A](m * p);
}

fn main() {}
