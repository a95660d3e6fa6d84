// `dot` with a scalar argument: the error points at the call.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    scalar m;
    derive acc = dot(m, p) * p;
}

fn main() {}
