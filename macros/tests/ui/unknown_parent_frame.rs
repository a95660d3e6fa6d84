// A frame whose parent is not declared: the error points at the parent's name.
dtilde_macros::kernels! {
    frame A;
    frame B in C turns w;
    vector p fixed in B;
    derive acc = dd[A](p);
}

fn main() {}
