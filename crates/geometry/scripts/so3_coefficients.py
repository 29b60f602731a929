from mpmath import mp, mpf, sin, cos, cot, bernoulli, factorial, fraction
mp.dps = 50
for n in range(1,10):
    c = abs(bernoulli(2*n))/factorial(2*n)
    print(n-1, c, 1/c)
def sinc(t): return sin(t)/t
def B(t): return (1-cos(t))/t**2
def C(t): return (t-sin(t))/t**3
def D(t): return 1/t**2 - (1+cos(t))/(2*t*sin(t))
for t in ['1e-8','1e-4','0.1','0.3','0.49','0.4999999','0.5','0.5000001','0.7','1','2','3']:
    t=mpf(t)
    print(t, mp.nstr(sinc(t),20), mp.nstr(B(t),20), mp.nstr(C(t),20), mp.nstr(D(t),20))
