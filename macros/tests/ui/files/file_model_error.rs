// An error in a model file: the message gives its line and column in the file, not those of this
// invocation (the path is relative to the UI tests' project, in the target directory).
dtilde_macros::kernels!(file = "../../../../macros/tests/ui/files/models/unknown_name.dtl");

fn main() {}
