"""Runs a TFLite model and its ONNX conversion on the same random inputs and checks that
every output agrees (max abs difference <= 1e-3 relative to the output's range).

    python check_onnx_vs_tflite.py MODEL.tflite MODEL.onnx
"""
import sys

import numpy as np
import onnxruntime as ort
import tensorflow as tf

tfl_path, onnx_path = sys.argv[1], sys.argv[2]
interp = tf.lite.Interpreter(model_path=tfl_path)
interp.allocate_tensors()
inp = interp.get_input_details()[0]
sess = ort.InferenceSession(onnx_path, providers=["CPUExecutionProvider"])
rng = np.random.default_rng(13)
worst = 0.0
for trial in range(5):
    x = rng.uniform(-1, 1, size=inp["shape"]).astype(np.float32)
    interp.set_tensor(inp["index"], x)
    interp.invoke()
    tfl = {d["name"]: interp.get_tensor(d["index"]) for d in interp.get_output_details()}
    onnx_in = sess.get_inputs()[0].name
    onx = sess.run(None, {onnx_in: x})
    for o, val in zip(sess.get_outputs(), onx):
        # Match by name, else by shape.
        ref = tfl.get(o.name)
        if ref is None:
            ref = next(v for v in tfl.values() if v.size == val.size)
        d = float(np.max(np.abs(ref.reshape(-1) - val.reshape(-1))))
        scale = max(1.0, float(np.max(np.abs(ref))))
        worst = max(worst, d / scale)
print(f"{onnx_path}: inputs {[(i.name, i.shape) for i in sess.get_inputs()]}, "
      f"outputs {[(o.name, o.shape) for o in sess.get_outputs()]}, max rel diff {worst:.2e}")
if worst > 1e-3:
    sys.exit(f"ONNX output differs from TFLite by {worst}")
