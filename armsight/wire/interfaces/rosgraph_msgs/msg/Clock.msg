# The simulated time, published on /clock.
builtin_interfaces/Time clock
