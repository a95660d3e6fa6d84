// A body whose inertia tensor moves in its frame but that names no relative angular momentum
// (`spin`): the error points at the body.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    tensor J moves in B;
    body P in B { mass m; inertia J; }
}

fn main() {}
