// Validates glTF/GLB files with the Khronos glTF-Validator.
// Reads one file path per line on stdin and writes one JSON line per file on stdout:
// {"path": ..., "issues": {numErrors, numWarnings, numInfos, numHints, messages: [...]}}
// A long-running process, so the test suite pays Node's start-up once, not per file.
"use strict";
const fs = require("fs");
const path = require("path");
const readline = require("readline");
const validator = require("gltf-validator");

async function validate(file) {
  const data = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 0, // no limit
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        const target = path.resolve(path.dirname(file), decodeURIComponent(uri));
        fs.readFile(target, (err, bytes) => (err ? reject(err.toString()) : resolve(new Uint8Array(bytes))));
      }),
  });
  return { path: file, validatorVersion: report.validatorVersion, issues: report.issues };
}

const queue = [];
let busy = false;
async function drain() {
  if (busy) return;
  busy = true;
  while (queue.length) {
    const file = queue.shift();
    let line;
    try {
      line = JSON.stringify(await validate(file));
    } catch (err) {
      line = JSON.stringify({ path: file, error: String(err) });
    }
    process.stdout.write(line + "\n");
  }
  busy = false;
}

const rl = readline.createInterface({ input: process.stdin });
rl.on("line", (file) => {
  if (file.trim()) {
    queue.push(file.trim());
    drain();
  }
});
