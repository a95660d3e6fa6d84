// Two bodies of one name: the error points at the second name.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m, k;
    body P in B { mass m; }
    body P in B { mass k; }
}

fn main() {}
