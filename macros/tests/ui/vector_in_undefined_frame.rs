// A vector at home in a frame that is not declared: the error points at the frame's name.
dtilde_macros::kernels! {
    frame A;
    vector p fixed in B;
    derive acc = dd[A](p);
}

fn main() {}
