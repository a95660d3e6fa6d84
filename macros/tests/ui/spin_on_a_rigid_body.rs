// A `spin` on a body whose inertia tensor is fixed in its frame: the error points at the spin.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    tensor I fixed in B;
    vector h moves in B;
    body P in B { mass m; inertia I; spin h; }
}

fn main() {}
