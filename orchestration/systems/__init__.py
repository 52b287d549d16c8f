"""What is simulated: a co-simulation system as data (components, parameters, connections, steps, coupling), the
built-in scenarios, the follower chains found in a system, and its SSP form for outside hosts."""
