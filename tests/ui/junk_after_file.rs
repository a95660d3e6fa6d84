// Something other than `, option` after the model file: the error points at it.
dtilde_macros::kernels!(file = "symbolic/models/paper.dtl" naive);

fn main() {}
