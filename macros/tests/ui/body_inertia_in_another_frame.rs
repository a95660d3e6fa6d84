// A body whose inertia tensor is at home in another frame than the body: the error points at
// the tensor.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    tensor K fixed in A;
    body P in B { mass m; inertia K; }
}

fn main() {}
