// A `spin` that is not a vector moving in the body's frame: the error points at the spin.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    scalar m;
    tensor J moves in B;
    vector q moves in A;
    body P in B { mass m; inertia J; spin q; }
}

fn main() {}
