"""The code of the entry-point scripts in train/ and eval/: each script is a shim over one
module here, so tests and other code import the package, never a script file."""
