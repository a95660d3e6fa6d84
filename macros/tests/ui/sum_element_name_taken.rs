// A sum whose element has the name of a vector of the model: the error points at the element.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    vector p fixed in B;
    vector q moves in A;
    body P in B { mass m; at p; }
    derive e = sum p in (P) { m_p * q };
}

fn main() {}
