// Two inputs whose names are one identifier in Rust: the error points at the equation's name.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns W;
    vector p, P fixed in B;
    derive acc = dd[A](p) + dd[A](P);
}

fn main() {}
