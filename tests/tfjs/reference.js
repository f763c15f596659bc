// The outputs of a TensorFlow.js graph model, as TensorFlow.js itself computes them (WASM
// backend), for the tests to compare sg3d's runtimes with (tests/centernet_test.cc).
// Usage: node reference.js TFJS_DIR MODEL.json MODEL.bin SIDE OUTPUT[,OUTPUT...] INPUT.rgb
// INPUT.rgb: SIDE x SIDE x 3 bytes, RGB, row by row (NHWC, values 0..255). Writes each output's
// float32 values (NHWC) to INPUT.rgb.K.f32 and prints its shape.
const [tfjsDir, jsonPath, binPath, side, names, input] = process.argv.slice(2);
const tf = require(tfjsDir + '/node_modules/@tensorflow/tfjs-core');
const wasm = require(tfjsDir + '/node_modules/@tensorflow/tfjs-backend-wasm');
const tfc = require(tfjsDir + '/node_modules/@tensorflow/tfjs-converter');
const fs = require('fs');

(async () => {
  wasm.setWasmPaths(tfjsDir + '/node_modules/@tensorflow/tfjs-backend-wasm/dist/');
  await tf.setBackend('wasm');
  const j = JSON.parse(fs.readFileSync(jsonPath));
  const bin = fs.readFileSync(binPath);
  const model = await tfc.loadGraphModel(tf.io.fromMemory({
    modelTopology: j.modelTopology,
    weightSpecs: [].concat(...j.weightsManifest.map((g) => g.weights)),
    weightData: bin.buffer.slice(bin.byteOffset, bin.byteOffset + bin.byteLength)}));
  const n = +side;
  const raw = fs.readFileSync(input);
  if (raw.length !== n * n * 3) throw new Error(`${input}: expected ${n * n * 3} bytes`);
  const x = tf.tensor4d(Float32Array.from(raw), [1, n, n, 3]);
  const outs = [].concat(model.execute(x, names.split(',')));
  for (let k = 0; k < outs.length; k++) {
    fs.writeFileSync(`${input}.${k}.f32`, Buffer.from((await outs[k].data()).buffer));
    console.log(outs[k].shape.join('x'));
  }
})().catch((e) => { console.error(String(e)); process.exit(1); });
