// An expression that names nothing of the model: the error points at the name.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive acc = dd[A](p + q);
}

fn main() {}
