// A derivative seen from a frame that is not declared: the error points at the frame's name.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive acc = dd[B](p);
}

fn main() {}
