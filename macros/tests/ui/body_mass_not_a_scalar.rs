// A body whose mass names a vector: the error points at the name.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    vector p fixed in B;
    body P in B { mass p; at p; }
}

fn main() {}
