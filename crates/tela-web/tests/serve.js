// A static file server on 127.0.0.1 for the built page (target/web/), with
// the MIME types a browser needs (application/wasm for streaming compilation).
//   node crates/tela-web/tests/serve.js DIR [PORT]     (PORT 0: any free port)
// As a module: serve(roots, port) -> Promise<{server, url}>; roots maps URL
// prefixes to folders, e.g. {'/': 'target/web', '/test-scenes/': 'crates/tela-web/tests/scenes'}.
'use strict';
const http = require('http');
const fs = require('fs');
const path = require('path');

const TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.wasm': 'application/wasm',
  '.toml': 'text/plain; charset=utf-8',
  '.png': 'image/png',
  '.json': 'application/json',
};

function serve(roots, port = 0) {
  const prefixes = Object.keys(roots).sort((a, b) => b.length - a.length);
  const server = http.createServer((req, res) => {
    const url = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    const prefix = prefixes.find((p) => url.startsWith(p));
    const root = path.resolve(roots[prefix]);
    let file = path.resolve(root, '.' + url.slice(prefix.length - 1));
    if (!file.startsWith(root)) {
      res.writeHead(403).end('outside the served folder');
      return;
    }
    if (fs.existsSync(file) && fs.statSync(file).isDirectory()) file = path.join(file, 'index.html');
    fs.readFile(file, (err, data) => {
      if (err) {
        res.writeHead(404, { 'content-type': 'text/plain' }).end(`not found: ${url}`);
        return;
      }
      res.writeHead(200, {
        'content-type': TYPES[path.extname(file)] || 'application/octet-stream',
        'cache-control': 'no-store',
      });
      res.end(data);
    });
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(port, '127.0.0.1', () => resolve({ server, url: `http://127.0.0.1:${server.address().port}/` }));
  });
}

module.exports = { serve };

if (require.main === module) {
  const dir = process.argv[2] || 'target/web';
  const port = Number(process.argv[3] || 8080);
  if (!fs.existsSync(path.join(dir, 'index.html'))) {
    console.error(`serve: ${dir}/index.html is missing\n  fix: build the page first: bash scripts/web.sh`);
    process.exit(1);
  }
  serve({ '/': dir }, port).then(({ url }) => console.log(`tela web: serving ${dir} at ${url} (ctrl-c stops)`),
    (e) => {
      console.error(`serve: cannot listen on 127.0.0.1:${port}: ${e.message}\n  fix: pick another port: bash scripts/web.sh serve PORT`);
      process.exit(1);
    });
}
