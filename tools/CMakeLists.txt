# Command-line programs. Thin: argument parsing and printing over the layer libraries.
