"""Tools around the units: build-fmus, compliance checks, the host environment for C hosts."""
