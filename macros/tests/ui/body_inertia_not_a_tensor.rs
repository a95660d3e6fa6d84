// A body whose inertia names a vector: the error points at the name.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    vector p fixed in B;
    body P in B { mass m; at p; inertia p; }
}

fn main() {}
