// Validate glTF/GLB files with the Khronos glTF Validator (npm package gltf-validator) and
// print the JSON report on stdout. Usage: node tests/js/validate_gltf.mjs FILE [FILE...]
// One file: its report. Several: a JSON array of their reports, in the order given (one
// process, the validator loaded once).
// Exit status: 0 when the validator ran (read the reports for errors and warnings), 2 on bad
// usage or when the validator could not run at all.
import { readFile } from "node:fs/promises";
import { basename } from "node:path";
import validator from "gltf-validator";

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node validate_gltf.mjs FILE.glb [FILE.glb...]");
  process.exit(2);
}
try {
  const reports = [];
  for (const file of files) {
    const bytes = new Uint8Array(await readFile(file));
    reports.push(await validator.validateBytes(bytes, {
      uri: basename(file),
      maxIssues: 0,
      writeTimestamp: false,
    }));
  }
  const out = files.length === 1 ? reports[0] : reports;
  process.stdout.write(JSON.stringify(out, null, 2) + "\n");
} catch (err) {
  console.error(`validation failed: ${err}`);
  process.exit(2);
}
