// A tensor used directly in an expression, not through a sum over bodies: the error points at it.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    tensor I fixed in B;
    vector p fixed in B;
    body P in B { mass m; at p; inertia I; }
    derive e = I;
}

fn main() {}
