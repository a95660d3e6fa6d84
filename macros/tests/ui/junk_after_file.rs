// Something other than `, option` after the model file: the error points at it.
dtilde_macros::kernels!(file = "models/arm.dtl" naive);

fn main() {}
