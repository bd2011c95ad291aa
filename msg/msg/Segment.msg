# One quintic segment of one joint: q(t) = sum_k coefficients[k] * (t - start)^k for t in [start, start + duration].
string joint
builtin_interfaces/Time start
float64 duration
float64[6] coefficients
