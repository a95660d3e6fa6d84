// A sum over a body the model does not declare: the error points at its name.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    vector p fixed in B;
    vector q moves in A;
    body P in B { mass m; at p; }
    derive e = sum j in (Q) { m_j * q };
}

fn main() {}
