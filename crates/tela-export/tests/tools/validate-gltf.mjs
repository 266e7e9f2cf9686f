// Validates a .glb with the Khronos glTF validator: prints the report's
// counts and messages, exits 1 if it holds an error (2 on a usage error).
import { readFile } from "node:fs/promises";
import { validateBytes } from "gltf-validator";

const file = process.argv[2];
if (!file) {
  console.error("usage: node validate-gltf.mjs FILE.glb");
  process.exit(2);
}
const report = await validateBytes(new Uint8Array(await readFile(file)), { maxIssues: 100 });
const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints`);
for (const m of messages) {
  console.log(`  [${["error", "warning", "info", "hint"][m.severity]}] ${m.code} at ${m.pointer ?? "-"}: ${m.message}`);
}
process.exit(numErrors > 0 ? 1 : 0);
