#!/usr/bin/env node
// Validate glTF/GLB files with the official Khronos glTF Validator (npm "gltf-validator").
// Usage: node tools/validate-gltf.js FILE...   One summary line per file on stdout, each error on
// stderr; exit 0 when no file has errors, 1 when any has errors or cannot be read, 2 when the
// validator module cannot be found.
// The module is found through NODE_PATH, else <repo>/build/node/node_modules (where the
// bootstrap installs it: npm install --prefix <repo>/build/node gltf-validator).
'use strict';
const fs = require('fs');
const path = require('path');

function loadValidator() {
  const tries = [];
  for (const dir of (process.env.NODE_PATH || '').split(path.delimiter).filter(Boolean))
    tries.push(path.join(dir, 'gltf-validator'));
  tries.push(path.join(__dirname, '..', 'build', 'node', 'node_modules', 'gltf-validator'));
  tries.push('gltf-validator');
  for (const t of tries) {
    try { return require(t); } catch (e) { /* next */ }
  }
  return null;
}

async function main() {
  const files = process.argv.slice(2);
  if (!files.length) {
    console.error('usage: validate-gltf.js FILE...');
    return 2;
  }
  const validator = loadValidator();
  if (!validator) {
    console.error('validate-gltf: gltf-validator not found (set NODE_PATH or run npm install --prefix build/node gltf-validator)');
    return 2;
  }
  let status = 0;
  for (const file of files) {
    let bytes;
    try { bytes = new Uint8Array(fs.readFileSync(file)); } catch (e) {
      console.error(`${file}: cannot read (${e.code || e.message})`);
      status = 1;
      continue;
    }
    const dir = path.dirname(file);
    const report = await validator.validateBytes(bytes, {
      uri: path.basename(file),
      maxIssues: 1000,
      externalResourceFunction: (uri) => new Promise((resolve, reject) => {
        fs.readFile(path.join(dir, decodeURIComponent(uri)), (err, data) => err ? reject(err.toString()) : resolve(new Uint8Array(data)));
      }),
    });
    const is = report.issues;
    console.log(`${file}: ${is.numErrors} errors, ${is.numWarnings} warnings, ${is.numInfos} infos, ${is.numHints} hints`);
    for (const m of is.messages) {
      if (m.severity === 0) console.error(`${file}: error ${m.code} at ${m.pointer || m.offset || '?'}: ${m.message}`);
      else if (m.severity === 1 && process.env.T2S_VALIDATE_VERBOSE) console.error(`${file}: warning ${m.code}: ${m.message}`);
    }
    if (is.numErrors > 0) status = 1;
  }
  return status;
}

main().then((rc) => process.exit(rc), (e) => { console.error(`validate-gltf: ${e.message || e}`); process.exit(2); });
