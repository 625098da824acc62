"""Example run descriptions, shipped with the package (`stewart-sim example-config`)."""
