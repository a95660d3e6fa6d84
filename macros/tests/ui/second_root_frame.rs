// Two frames without a parent: the error points at the second one.
dtilde_macros::kernels! {
    frame A;
    frame B;
    vector p fixed in B;
    derive acc = dd[A](p);
}

fn main() {}
