// A body without a mass: the error points at the end of its declaration.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    tensor I fixed in B;
    body P in B { inertia I; }
}

fn main() {}
