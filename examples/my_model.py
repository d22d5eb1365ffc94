#!/usr/bin/env python3
"""A limit state for `ormp reliability mcs|akmcs --model-cmd`, as an example of wrapping
your own simulator.

Run it as

    ormp reliability akmcs --model-cmd "python3 examples/my_model.py" --dim 2 \
        --dist std-normal --population 100000 --seed 1

The protocol: JSON lines, UTF-8, one object per line.

* ormp writes one request per point on this program's stdin:
      {"id": 17, "x": [0.31, -1.2]}
  (`x` has --dim numbers; ids are unsigned integers, not necessarily consecutive.)
* This program answers each request with one line on stdout, flushed:
      {"id": 17, "y": [4.05]}
  `y` holds the outputs: --n-outputs numbers, or as many as the first reply has, every
  time. ormp uses g = y[--output] - --threshold (defaults: output 0, threshold 0), and a
  point fails when g < 0. Replies may come in any order (answer in parallel if you like).
* A point that cannot be evaluated is answered with an error, which stops the run and is
  shown to the user together with the id and the input:
      {"id": 17, "error": "mesh generation failed"}
  (Never answer NaN or Infinity: they are not JSON.)
* Anything else goes to stderr (ormp passes it through and shows its last lines if the
  program dies). Nothing but replies may be printed on stdout.
* When stdin closes, exit. A reply must come within --timeout seconds (default 60).

The model here is the four-branch series system of Echard, Gayton and Lemaire (2011), with
two standard normal inputs and k = 6: the same as `--model four-branch`, whose published
Monte Carlo failure probability is 4.416e-3. Replace `limit_state` with a call of your
simulator.
"""

import json
import math
import sys

K = 6.0
S = math.sqrt(0.5)  # 1 / sqrt(2)


def limit_state(x):
    """g(x1, x2): safe when >= 0."""
    if len(x) != 2:
        raise ValueError(f"expected 2 inputs, got {len(x)}")
    a, b = x
    q = 3.0 + 0.1 * (a - b) * (a - b)
    return min(q - (a + b) * S, q + (a + b) * S, (a - b) + K * S, (b - a) + K * S)


def main():
    for line in sys.stdin:
        if not line.strip():
            continue
        request = json.loads(line)
        rid = request["id"]
        try:
            g = limit_state([float(v) for v in request["x"]])
            if not math.isfinite(g):
                raise ValueError(f"g = {g} is not finite")
            reply = {"id": rid, "y": [g]}
        except (ValueError, TypeError) as e:
            reply = {"id": rid, "error": str(e)}
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
