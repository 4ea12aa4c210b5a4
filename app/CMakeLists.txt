# The flagella application (added with the IB coupling).
