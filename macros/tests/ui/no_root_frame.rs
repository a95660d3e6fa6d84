// Every frame has a parent, so none is the root: the error points at the first frame.
dtilde_macros::kernels! {
    frame A in B turns u;
    frame B in A turns v;
    vector p fixed in B;
    derive acc = dd[A](p);
}

fn main() {}
