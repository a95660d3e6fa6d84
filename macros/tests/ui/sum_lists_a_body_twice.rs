// A sum that lists one body twice: the error points at the second mention.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    vector p fixed in B;
    vector q moves in A;
    body P in B { mass m; at p; }
    derive e = sum j in (P, P) { m_j * q };
}

fn main() {}
