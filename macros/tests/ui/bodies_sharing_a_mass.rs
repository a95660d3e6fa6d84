// Two bodies with one mass symbol: the error points at the second body's mass.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    vector p fixed in B;
    body P in B { mass m; at p; }
    body R in B { mass m; at p; }
}

fn main() {}
