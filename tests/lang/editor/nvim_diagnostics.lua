-- Headless Neovim with its built-in LSP client attached to `dvti lsp`: opens a scenario
-- and writes the diagnostics that arrive (one line each) to $DVTI_OUT.
local dvti = os.getenv("DVTI_BIN")
local file = os.getenv("DVTI_FILE")
local out = os.getenv("DVTI_OUT")
vim.cmd("edit " .. vim.fn.fnameescape(file))
local buf = vim.api.nvim_get_current_buf()
local client = vim.lsp.start_client({
  name = "dvti",
  cmd = { dvti, "lsp" },
  root_dir = vim.fn.fnamemodify(file, ":p:h"),
})
vim.lsp.buf_attach_client(buf, client)
vim.wait(30000, function()
  return #vim.diagnostic.get(buf) > 0
end, 50)
local lines = {}
for _, d in ipairs(vim.diagnostic.get(buf)) do
  local code = d.code or (d.user_data and d.user_data.lsp and d.user_data.lsp.code) or ""
  table.insert(lines, string.format("%d:%d %s %s", d.lnum, d.col, code, d.message:gsub("\n", " | ")))
end
if #lines == 0 then
  table.insert(lines, "no diagnostics")
end
vim.fn.writefile(lines, out)
vim.lsp.stop_client(client)
vim.wait(5000, function()
  return vim.lsp.client_is_stopped(client)
end, 50)
vim.cmd("qa!")
