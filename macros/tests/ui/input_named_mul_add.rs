dtilde_macros::kernels! {
    frame A;
    frame B in A turns W;
    vector p fixed in B;
    scalar mul_add;
    derive e = mul_add * (W ^ p);
}

fn main() {}
