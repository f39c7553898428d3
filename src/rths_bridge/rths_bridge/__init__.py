"""Bridge substructure: Euler-Bernoulli beam and FE models, truck loading, impulse-response kernels and the convolution-integral engine."""
