// A frame declared twice: the error points at the second declaration.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    frame B in A turns v;
    vector p fixed in B;
    derive acc = dd[A](p);
}

fn main() {}
