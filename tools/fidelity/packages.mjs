// The npm packages of the fidelity tools live outside the repo (make fidelity installs them
// into the build folder); this finds them and says how to install them when they are absent.

import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');

/// $FIDELITY_MODULES, else build/fidelity/node_modules of this repo.
export const defaultModulesDir = process.env.FIDELITY_MODULES || path.join(repoRoot, 'build', 'fidelity', 'node_modules');

/// A require() that resolves every package (and the wasm binary) from `modulesDir`; exits with
/// a message naming the folder when `packageName` is not installed there.
export function requireFrom(modulesDir, packageName, tool) {
  const absolute = path.resolve(modulesDir);
  if (!fs.existsSync(path.join(absolute, packageName, 'package.json'))) {
    console.error(`${tool}: ${packageName} is not installed in ${absolute}`);
    console.error('  install it with `make fidelity` (or tools/fidelity/run.sh), or point --modules /');
    console.error('  FIDELITY_MODULES at a node_modules folder installed from tools/fidelity/package.json');
    process.exit(2);
  }
  return createRequire(path.join(absolute, '..', 'resolve-from-here.js'));
}
