// A mode that zeroes a name the model does not declare: the error points at the name.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    vector p fixed in B;
    mode still { zero w, q; }
    derive acc = dd[A](p);
}

fn main() {}
