// Ambient names this package's own type-check needs without DOM or Node types (consumers bring their own).
interface ImportMeta {
  url: string;
}
declare var URL: { new (url: string, base?: string): { readonly href: string } };
