// A sum that needs the second moment of the elements' velocities in their frame, which neither
// the inertia tensor nor the spin gives: the error points at the equation.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    tensor J moves in B;
    vector p fixed in B;
    vector h moves in B;
    vector q moves in A;
    body P in B { mass m; at p; inertia J; spin h; }
    derive e = sum j in (P) { m_j * (d[B](j) ^ (q ^ d[B](j))) };
}

fn main() {}
