// A doc comment on a rule of a mode, where only items take them: the error points at the comment.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    vector p fixed in B;
    mode still {
        /// The joint does not turn.
        zero w;
    }
    derive acc = dd[A](p);
}

fn main() {}
