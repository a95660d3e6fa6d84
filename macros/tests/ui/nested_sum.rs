// A sum over bodies inside another one: the error points at the inner sum.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    vector p fixed in B;
    body P in B { mass m; at p; }
    derive e = sum j in (P) { m_j * (sum k in (P) { m_k * k } ^ j) };
}

fn main() {}
