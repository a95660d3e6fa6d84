// A sum whose summand is a scalar: the error points at the sum.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    vector p fixed in B;
    body P in B { mass m; at p; }
    derive e = sum j in (P) { m_j };
}

fn main() {}
