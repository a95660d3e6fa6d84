// Two frames that are each other's parent: the error points at the first frame of the cycle.
dtilde_macros::kernels! {
    frame A;
    frame B in C turns u;
    frame C in B turns v;
    vector p fixed in C;
    derive acc = dd[A](p);
}

fn main() {}
