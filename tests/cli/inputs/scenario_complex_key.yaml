name: complex
? [a, b]
: 1
phases:
  - {name: p, mode: collaborative, duration_s: 0.01}
