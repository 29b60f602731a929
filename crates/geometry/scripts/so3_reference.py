from mpmath import mp, mpf, matrix, sin, cos, sqrt
import random
mp.dps = 40
random.seed(12345)
ws = []
for t in [1e-8, 1e-4, 0.3, 0.5*(1-1e-15), 0.5, 0.999999, 1.0, 1.000001, 1.5707963267948966, 2.0943951023931953, 2.5, 3.0, 3.1405926535897932, 3.14159264358979, 3.141592653589793, 4.0, 9.387801901084975]:
    for k in range(3):
        while True:
            a = [random.uniform(-1,1) for _ in range(3)]
            n = sum(x*x for x in a)**0.5
            if 0.1 < n <= 1: break
        w = [x/n*t for x in a]
        ws.append(w)
out = []
for w in ws:
    W = [mpf(x) for x in w]
    t = sqrt(sum(x*x for x in W))
    a = [x/t for x in W]
    c, s = cos(t), sin(t)
    K = [[0,-a[2],a[1]],[a[2],0,-a[0]],[-a[1],a[0],0]]
    R = [[ (c if i==j else 0) + s*K[i][j] + (1-c)*a[i]*a[j] for j in range(3)] for i in range(3)]
    out.append((w, [float(R[i][j]) for i in range(3) for j in range(3)]))
print("const EXP_REFERENCE: [([f64; 3], [f64; 9]); %d] = [" % len(out))
for w, r in out:
    print("    ([%s], [%s])," % (", ".join(repr(x) for x in w), ", ".join(repr(x) for x in r)))
print("];")
