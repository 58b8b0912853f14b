// Validate a glTF/GLB file with the Khronos glTF Validator (npm package gltf-validator) and
// print its JSON report on stdout. Usage: node tests/js/validate_gltf.mjs FILE
// Exit status: 0 when the validator ran (read the report for errors and warnings), 2 on bad
// usage or when the validator could not run at all.
import { readFile } from "node:fs/promises";
import { basename } from "node:path";
import validator from "gltf-validator";

const file = process.argv[2];
if (!file) {
  console.error("usage: node validate_gltf.mjs FILE.glb");
  process.exit(2);
}
try {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: basename(file),
    maxIssues: 0,
    writeTimestamp: false,
  });
  process.stdout.write(JSON.stringify(report, null, 2) + "\n");
} catch (err) {
  console.error(`validation failed: ${err}`);
  process.exit(2);
}
