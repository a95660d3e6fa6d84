// `a ^ b ^ c` reads differently to different people: the error points at the second `^`.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    vector p fixed in B;
    derive acc = w ^ w ^ p;
}

fn main() {}
