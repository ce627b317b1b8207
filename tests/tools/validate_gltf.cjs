// Validate glTF files (.glb, or .gltf with its buffers) with the Khronos glTF-Validator (npm
// package gltf-validator). Usage: node validate_gltf.cjs MODULE_DIR FILE...
// Prints, per file, one JSON line: {file, errors, warnings, infos, hints, messages (errors and
// warnings: code and pointer)}; exits 1 if any file has an error.
const validator = require(process.argv[2]);
const fs = require("fs");
const path = require("path");

async function main() {
  let failed = 0;
  for (const file of process.argv.slice(3)) {
    const dir = path.dirname(file);
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 50,
      externalResourceFunction: (uri) =>
        new Promise((resolve, reject) => {
          fs.readFile(path.join(dir, decodeURIComponent(uri)), (err, data) =>
            err ? reject(err.toString()) : resolve(new Uint8Array(data)));
        }),
    });
    const i = report.issues;
    const messages = i.messages
      .filter((m) => m.severity <= 1)
      .map((m) => m.code + " at " + m.pointer + ": " + m.message);
    console.log(JSON.stringify({
      file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos,
      hints: i.numHints, messages,
    }));
    if (i.numErrors > 0) failed += 1;
  }
  process.exit(failed ? 1 : 0);
}
main().catch((e) => { console.error(e); process.exit(2); });
