// A kernel with the name of an item the macro defines itself (`eval_tensor`): one error, at the
// equation's name.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns W;
    vector p fixed in B;
    mode tensor { zero W; }
    derive eval = dd[A](p);
}

fn main() {}
