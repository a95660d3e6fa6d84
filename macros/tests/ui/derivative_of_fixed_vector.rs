// The name of a local derivative of a vector fixed in its frame, which has none: the error points at the name.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    vector p fixed in B;
    derive acc = dB_p + w ^ p;
}

fn main() {}
