// A misspelt keyword: the error points at it.
dtilde_macros::kernels! {
    frame A;
    vectr p moves in A;
    derive acc = dd[A](p);
}

fn main() {}
