"""tf2onnx for TFLite models with sparse (DENSIFY) weights, such as MediaPipe's
face_detection_full_range_sparse.tflite, which tf2onnx 1.17 cannot read.

    python tf2onnx_densify.py MODEL.tflite OUT.onnx

Each sparse constant is replaced by its dense value, taken from TensorFlow Lite's own
interpreter (the output of the DENSIFY op that reads it), and DENSIFY becomes Identity; the
rest is tf2onnx's ordinary `--tflite ... --opset 13` conversion. The caller checks the result
against the TFLite interpreter (check_onnx_vs_tflite.py).
"""
import sys

import numpy as np
import tensorflow as tf
from tf2onnx import convert, tflite_utils
from tf2onnx.handler import tf_op
from tf2onnx.tflite import Model

tfl_path, out_path = sys.argv[1], sys.argv[2]
data = open(tfl_path, "rb").read()
model = Model.Model.GetRootAsModel(data, 0)
graph = model.Subgraphs(0)

# Without the XNNPACK delegate: it takes the DENSIFY outputs into its own storage.
interp = tf.lite.Interpreter(
    model_path=tfl_path,
    experimental_preserve_all_tensors=True,
    experimental_op_resolver_type=tf.lite.experimental.OpResolverType.BUILTIN_WITHOUT_DEFAULT_DELEGATES,
)
interp.allocate_tensors()
inp = interp.get_input_details()[0]
interp.set_tensor(inp["index"], np.zeros(inp["shape"], np.float32))
interp.invoke()

# Sparse buffer bytes -> dense value (the DENSIFY op's output for that input).
dense_by_bytes = {}
for i in range(graph.OperatorsLength()):
    op = graph.Operators(i)
    code = model.OperatorCodes(op.OpcodeIndex())
    builtin = max(code.BuiltinCode(), code.DeprecatedBuiltinCode())
    if builtin != 124:  # BuiltinOperator.DENSIFY
        continue
    src = graph.Tensors(op.Inputs(0))
    raw = model.Buffers(src.Buffer()).DataAsNumpy().tobytes()
    dense_by_bytes[raw] = interp.get_tensor(op.Outputs(0)).copy()
print(f"{tfl_path}: {len(dense_by_bytes)} sparse constants densified")

orig_make = tflite_utils.tensor_util.MakeNdarray


class _TensorUtil:
    @staticmethod
    def MakeNdarray(t):  # noqa: N802 (tf's name)
        dense = dense_by_bytes.get(t.tensor_content)
        if dense is not None:
            return dense
        return orig_make(t)


tflite_utils.tensor_util = _TensorUtil

# The sparse tensor's declared shape is the dense one, so a later reshape of the bytes
# is not needed: DENSIFY is then the identity.
@tf_op("TFL_DENSIFY")
class TflDensify:
    @classmethod
    def version_1(cls, ctx, node, **kwargs):
        node.type = "Identity"


sys.argv = ["tf2onnx.convert", "--tflite", tfl_path, "--output", out_path, "--opset", "13"]
convert.main()
