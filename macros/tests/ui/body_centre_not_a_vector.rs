// A body whose centre is a scalar: the error points at it.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m, k;
    body P in B { mass m; at k; }
}

fn main() {}
