// A sum whose summand is not proportional to the element's mass, which no body property
// reduces: the error points at the equation.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    tensor I fixed in B;
    vector p fixed in B;
    body P in B { mass m; at p; inertia I; }
    derive e = sum j in (P) { j };
}

fn main() {}
