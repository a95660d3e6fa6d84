// Parentheses nested 65 deep, past the limit of 64: the error points at the first one past it.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive acc =
        ((((((((((((((((((((((((((((((((
        ((((((((((((((((((((((((((((((((
        (p)
        ))))))))))))))))))))))))))))))))
        ))))))))))))))))))))))))))))))));
}

fn main() {}
