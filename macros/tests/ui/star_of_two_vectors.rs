// `*` of two vectors, which must be `^` or `dot`: the error points at the product.
dtilde_macros::kernels! {
    frame A;
    vector p, q moves in A;
    derive acc = p * q;
}

fn main() {}
