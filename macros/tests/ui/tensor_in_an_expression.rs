// A tensor where a vector must be (crossed, not applied to a vector): the error points at it.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    tensor I fixed in B;
    vector p fixed in B;
    body P in B { mass m; at p; inertia I; }
    derive e = I ^ p;
}

fn main() {}
