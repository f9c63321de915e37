// Playwright against `cryoatlas serve` on 127.0.0.1: the demo's atlas is made in a temporary
// directory, then served; Debian's chromium is the browser (no browser is downloaded).
const fs = require('fs');
const os = require('os');
const path = require('path');
const {defineConfig} = require('@playwright/test');

process.env.CRYOATLAS_BINARY ||= path.join(__dirname, '..', '..', 'build', 'bin', 'cryoatlas');
const binary = process.env.CRYOATLAS_BINARY;  // the specs run it too (the CLI's hash of a recipe)
// CRYOATLAS_WEB_ROOT=atlas/web serves the checkout's files instead of the built-in copy, so that an
// edited page is tested without a rebuild.
const webRoot = process.env.CRYOATLAS_WEB_ROOT ? ` --web-root "${path.resolve(process.env.CRYOATLAS_WEB_ROOT)}"` : '';
// A port of its own per run (workers load this file again and keep it through the environment).
process.env.CRYOATLAS_BROWSER_PORT ||= String(20000 + Math.floor(Math.random() * 20000));
const port = Number(process.env.CRYOATLAS_BROWSER_PORT);
const dir = process.env.CRYOATLAS_BROWSER_DIR || fs.mkdtempSync(path.join(os.tmpdir(), 'cryoatlas-browser-'));
process.env.CRYOATLAS_BROWSER_DIR = dir;  // workers load this file again: one atlas

// With the real data (../shared/data or $CRYOATLAS_DATA), the Visible Human colour slice stacked
// 30 times is a source 'vh' of 2048 x 1216 x 30 for the latency figures (latency.spec.js).
const data = process.env.CRYOATLAS_DATA || path.join(__dirname, '..', '..', '..', 'shared', 'data');
const vhSlice = path.join(data, 'vhf-slice', 'avf1432a.png');
let ingestVh = '';
if (fs.existsSync(vhSlice)) {
  process.env.CRYOATLAS_VH = 'vh';
  const stack = path.join(dir, 'vh-stack');
  fs.mkdirSync(stack, {recursive: true});
  for (let i = 0; i < 30; ++i) {
    const link = path.join(stack, `${String(i).padStart(2, '0')}.png`);
    if (!fs.existsSync(link)) fs.symlinkSync(vhSlice, link);
  }
  ingestVh = ` && "${binary}" ingest "${dir}/d/atlas" "${stack}" --name vh --modality rgb --spacing 0.33,0.33,1 --quiet`;
}

module.exports = defineConfig({
  testDir: __dirname,
  workers: 1,
  timeout: 60000,
  reporter: 'list',
  outputDir: path.join(dir, 'results'),
  use: {
    baseURL: `http://127.0.0.1:${port}`,
    viewport: {width: 1280, height: 900},
    launchOptions: {executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: ['--no-sandbox']},
  },
  webServer: {
    command: `"${binary}" demo "${dir}/d" --quiet >/dev/null${ingestVh} && exec "${binary}" serve "${dir}/d/atlas" --port ${port} --quiet${webRoot}`,
    url: `http://127.0.0.1:${port}/api/health`,
    timeout: 180000,
    reuseExistingServer: false,
  },
});
